! DC fills an array with TIME every 2 ms
GLOBAL REAL SAMPLES(2)(5)
GLOBAL INT I
DC SAMPLES, 5, 2, TIME, I
WHILE I < 30
  I = I + 1
END
