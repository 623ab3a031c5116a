! IF / ELSEIF / ELSE nested, in lines and in a BLOCK
GLOBAL INT V, OUT(6), INBLOCK(6)
WHILE V < 6
  IF V < 2
    IF V = 0; OUT(V) = 10; ELSE; OUT(V) = 11; END
  ELSEIF V < 4
    OUT(V) = 20 + V
  ELSE
    OUT(V) = 30
  END
  BLOCK
    IF V < 3; INBLOCK(V) = 1; ELSEIF V = 3; INBLOCK(V) = 2; ELSE; INBLOCK(V) = 3; END
  END
  V = V + 1
END
