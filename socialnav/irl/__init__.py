"""Inverse RL: deterministic MEDIRL (``medirl``) and the learned reward's probe (``reward_probe``).

The SVF and the demonstrations it compares against are ``socialnav.demos``. Submodules are imported explicitly
(``from socialnav.irl.medirl import ...``).
"""
