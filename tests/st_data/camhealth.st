(* Representative of what camgen emits: a double buffer STRUCT passed VAR_IN_OUT,
   2D arrays, nested FB instances, constants, RETAIN, and explicit conversions. *)
TYPE CamHealth_Buffer :
STRUCT
    Sample : ARRAY[0..1, 0..9999] OF LREAL;
    Boundary : ARRAY[0..1, 0..9999] OF BOOL;
    Full : ARRAY[0..1] OF BOOL;
    Dropped : UDINT;
END_STRUCT
END_TYPE

TYPE CamHealth_Mode : (Idle, Learning, Monitoring); END_TYPE

FUNCTION CamHealth_Sq : LREAL
VAR_INPUT
    X : LREAL;
END_VAR
CamHealth_Sq := X * X;
END_FUNCTION

FUNCTION_BLOCK CamHealth_Diff
VAR_INPUT
    X : LREAL;
    Boundary : BOOL;
END_VAR
VAR_OUTPUT
    Y : LREAL;
    Valid : BOOL;
    Run : DINT;
END_VAR
VAR CONSTANT
    WINDOW : DINT := 5;
END_VAR
VAR
    Tau : ARRAY[0..4] OF LREAL;
    i : DINT;
END_VAR
FOR i := 4 TO 1 BY -1 DO
    Tau[i] := Tau[i - 1];
END_FOR;
Tau[0] := X;
IF Boundary THEN
    Run := 1;
ELSIF Run < WINDOW THEN
    Run := Run + 1;
END_IF;
Valid := Run = WINDOW;
Y := Tau[0] - 4.0 * Tau[1] + 6.0 * Tau[2] - 4.0 * Tau[3] + Tau[4];
END_FUNCTION_BLOCK

FUNCTION_BLOCK CamHealth_Monitor
VAR_IN_OUT
    Buf : CamHealth_Buffer;
END_VAR
VAR_INPUT
    Enable : BOOL;
    Threshold : LREAL := 0.1;
    Bank : DINT;
END_VAR
VAR_OUTPUT
    Nrmse : LREAL;
    Model : ARRAY[0..1] OF LREAL;
    Mode : CamHealth_Mode := Idle;
    Alarm : BOOL;
END_VAR
VAR RETAIN
    RefModel : ARRAY[0..1] OF LREAL := [2(1.0)];
END_VAR
VAR
    Diff : CamHealth_Diff;
    Acc : LREAL;
    SumSq : LREAL;
    Count : UDINT;
    k : DINT;
END_VAR
VAR_TEMP
    e : LREAL;
END_VAR
IF NOT Enable THEN
    Mode := Idle;
    RETURN;
END_IF;
FOR k := 0 TO 9999 DO
    IF Buf.Boundary[Bank, k] AND k > 0 THEN
        EXIT;
    END_IF;
    Diff(X := Buf.Sample[Bank, k], Boundary := Buf.Boundary[Bank, k]);
    IF Diff.Valid AND (ABS(Diff.Y) <= 1.7976931348623157E308) THEN
        Acc := SQRT(Acc * Acc + CamHealth_Sq(X := Diff.Y) + DINT_TO_LREAL(Diff.Run));
        e := Diff.Y - RefModel[0];
        SumSq := SumSq + e * e;
        Count := Count + 1;
    END_IF;
END_FOR;
Buf.Full[Bank] := FALSE;
IF Count > 0 THEN
    Nrmse := SQRT(SumSq / UDINT_TO_LREAL(Count));
END_IF;
Model[0] := Acc;
Model[1] := Nrmse;
CASE Mode OF
    Idle: Mode := Learning;
    Learning: Mode := Monitoring;
ELSE
    Alarm := Nrmse > Threshold;
END_CASE;
END_FUNCTION_BLOCK
