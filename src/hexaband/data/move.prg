! hexaband sample: enable the motors, move the platform 20 mm along x and back, count the moves
GLOBAL INT MOVES
ENABLE ALL
PTP/r X, 20
TILL ^MST(X).#MOVE
MOVES = MOVES + 1
PTP/r X, -20
TILL ^MST(X).#MOVE
MOVES = MOVES + 1
STOP
