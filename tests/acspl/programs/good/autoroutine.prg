! ON fires on the rising edge of its condition, once per edge
GLOBAL INT TRIGGER, FIRED, K
WHILE K < 20
  K = K + 1
  IF K = 5; TRIGGER = 1; END
  IF K = 10; TRIGGER = 0; END
  IF K = 15; TRIGGER = 1; END
END
STOP
ON TRIGGER = 1
  FIRED = FIRED + 1
RET
