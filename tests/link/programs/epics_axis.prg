! One axis of the older EPICS SPiiPlus driver's BUFFER mode, in the constructs of the program
! that driver ships: the driver writes Done, target_pos, jog_vel and opReq of its axis, then
! sends "start <axis>, 1"; the IF below picks the operation and Done(Axis) = 1 tells it the
! operation is over. The buffer number is the axis; {AXIS} is filled in per buffer.
GLOBAL INT home_F(8)
GLOBAL INT home_R(8)
GLOBAL target_pos(8)
GLOBAL jog_vel(8)
GLOBAL Done(8)
GLOBAL opReq(8)
GLOBAL moves(8)
LOCAL Axis
LOCAL Buffer

if     opReq(Axis) = 1
    call ABS_MOVE
elseif opReq(Axis) = 2
    call REL_MOVE
elseif opReq(Axis) = 3
    call JOG_MOVE
END

opReq(Axis) = 0; Done(Axis) = 1
STOP

AUTOEXEC:
Buffer = {AXIS}
Axis = Buffer
DISP "Buffer {AXIS}: Axis:", Axis
FDEF(Axis).#SRL = 1 ! the default response of a software limit: kill the motion
FDEF(Axis).#SLL = 1
STOP

ABS_MOVE:
ptp(Axis),target_pos(Axis)
TILL ^MST(Axis).#MOVE
moves(Axis) = moves(Axis) + 1
RET

REL_MOVE:
PTP/r(Axis),target_pos(Axis)
TILL ^MST(Axis).#MOVE
moves(Axis) = moves(Axis) + 1
RET

JOG_MOVE:
jog/v(Axis),jog_vel(Axis)
TILL ^MST(Axis).#MOVE
RET

ON home_R(Axis)=1; DISP "Homing is not available on a band axis"; home_R(Axis) = 0; RET
