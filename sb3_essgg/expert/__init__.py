"""The oracle expert of thesis 6.4.1 and its demonstrations.

* :mod:`~sb3_essgg.expert.navigation` — the env's step rule and BFS distances on the grid;
* :mod:`~sb3_essgg.expert.cover` — greedy viewpoint set cover (eq. 15, threshold 0.8);
* :mod:`~sb3_essgg.expert.aco` — MMAS visiting order, Held–Karp and 2-opt/Or-opt references;
* :mod:`~sb3_essgg.expert.expert` — :class:`ExpertAgent` (plan + 2-step simulated lookahead);
* :mod:`~sb3_essgg.expert.report` — ``python -m sb3_essgg.expert.report``: the oracle baseline;
* :mod:`~sb3_essgg.expert.generate` — ``python -m sb3_essgg.expert.generate``: demonstrations
  and :func:`~sb3_essgg.expert.generate.load_demos`.
"""

# The two command-line modules are not imported here (``python -m`` would warn otherwise).
from sb3_essgg.envs.motion import next_pose
from sb3_essgg.expert.aco import aco_path, held_karp_path, reference_path
from sb3_essgg.expert.cover import greedy_cover
from sb3_essgg.expert.expert import ExpertAgent, LookaheadWeights
from sb3_essgg.expert.navigation import grid_graph

__all__ = ["ExpertAgent", "LookaheadWeights", "aco_path", "greedy_cover", "grid_graph",
           "held_karp_path", "next_pose", "reference_path"]
