! WAIT n costs n ms from its line's cycle; a TILL already true costs its line's cycle only
GLOBAL REAL T0, T1, T2
GLOBAL INT FLAG
T0 = TIME; WAIT 10
T1 = TIME
FLAG = 1
TILL FLAG = 1
T2 = TIME
