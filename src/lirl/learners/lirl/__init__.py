"""LIRL (paper §3): SAC plus MAER, LIM and MSPL, one file per part of the paper.

:mod:`.agent` composes them as Algorithm 1; :mod:`.maer_priorities` and :mod:`.sum_tree`
(§3.2's p_i), :mod:`.maer_memory` (§3.2's attention memory), :mod:`.lim_world_model` and
:mod:`.lim_imagination` (§3.3), :mod:`.mspl` (§3.4), :mod:`.state_encoder` (s_t, §3.5)
and :mod:`.config` (their settings). Each part switches off alone.
"""
