! Functions, precedence, bit operators and standard variables
GLOBAL REAL R, S, P
GLOBAL INT BT, M, F
R = SQRT(16) + ATAN2(0, 1) + POW(2, 10) - ABS(-3)
S = 2 + 3 * 4 - 10 / 4
BT = (6 & 3) | 8
P = MAX(MIN(5, 9), 2) + SIGN(-7) + FLOOR(2.7) + CEIL(2.2)
M = MST(0).#ENABLED
F = ^0
