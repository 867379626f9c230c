"""The learners (paper §3.5, §4.2.2): SAC, DDPG and PPO on one shared stack.

The observation encoder, replay and its windows, the networks and the mirror symmetry
live once; each algorithm file holds only what makes it different. LIRL's parts are in
:mod:`lirl.learners.lirl`, composed on the SAC core.
"""
