! Nested LOOP and a WHILE inside one BLOCK: all within one cycle
GLOBAL INT N, W, CYCLES
GLOBAL REAL T0, T1
T0 = TIME
BLOCK
  LOOP 10
    LOOP 20
      N = N + 1
    END
  END
  WHILE W < 50
    W = W + 1
  END
END
T1 = TIME
