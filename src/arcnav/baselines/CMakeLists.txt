# baselines: see issues
