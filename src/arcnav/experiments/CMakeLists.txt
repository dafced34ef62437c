# experiments: see issues
