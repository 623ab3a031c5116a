APOS(0) = 1
