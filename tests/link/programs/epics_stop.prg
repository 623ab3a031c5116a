! The stop buffer of the older EPICS driver's BUFFER mode: the driver writes
! "Done(n)=0;stop_all(n)=1;"; the autoroutine of that axis halts it and sets Done.
GLOBAL stop_all(8)
GLOBAL Done(8)
LOCAL Axis

STOP

STOP_MOVE:
stop Axis
HALT(Axis)
TILL ^MST(Axis).#MOVE
TILL ^PST(Axis).#RUN & ^PST(Axis).#AUTO,500
stop_all(Axis) = 0; Done(Axis) = 1;
RET

ON stop_all(0)=1; Axis=0;CALL STOP_MOVE; RET
ON stop_all(1)=1; Axis=1;CALL STOP_MOVE; RET
ON stop_all(2)=1; Axis=2;CALL STOP_MOVE; RET
ON stop_all(4)=1; Axis=4;CALL STOP_MOVE; RET
ON stop_all(5)=1; Axis=5;CALL STOP_MOVE; RET
ON stop_all(6)=1; Axis=6;CALL STOP_MOVE; RET
