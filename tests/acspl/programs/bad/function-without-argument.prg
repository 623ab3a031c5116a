GLOBAL REAL V
V = sin()
