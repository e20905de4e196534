r"""The learned dynamics model behind :class:`~pik_kernel.effects.network.NetworkEffects`.

* :mod:`~pik_kernel.dynamics.scene`: puzzles as graphs of bodies and static capsules;
* :mod:`~pik_kernel.dynamics.data`: training rollouts, generated in parallel and cached;
* :mod:`~pik_kernel.dynamics.network`: the interaction network;
* :mod:`~pik_kernel.dynamics.train`: training with checkpoints that resume;
* :mod:`~pik_kernel.dynamics.weights`: the shipped weights and their checksum.
"""
