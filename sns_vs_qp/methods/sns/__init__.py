"""SNS at the acceleration level: Algorithms 1-4 (``sns``), with the optimality check
(``sns-optimal``), and compiled (``sns-fast``)."""
