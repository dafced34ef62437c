# vehicle: see issues
