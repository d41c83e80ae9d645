IF Enable THEN
    (* Commands act on rising edges. *)
    IF Acknowledge AND NOT AckPrev THEN
        Latched := FALSE;
        Above := 0;
    END_IF;
    IF Relearn AND NOT RelearnPrev THEN
        RefValid := FALSE;
        RefCount := 0;
        FOR i := 0 TO ORDER - 1 DO
            RefSum[i] := 0.0;
        END_FOR;
        Latched := FALSE;
        Above := 0;
    END_IF;
    IF LoadReference AND NOT LoadPrev THEN
        Good := TRUE;
        FOR i := 0 TO ORDER - 1 DO
            IF NOT ((ABS(ExtReference[i]) > 0.0) AND (ABS(ExtReference[i]) <= MAX_VALUE)) THEN
                Good := FALSE;
            END_IF;
        END_FOR;
        IF Good THEN
            FOR i := 0 TO ORDER - 1 DO
                RefModel[i] := ExtReference[i];
            END_FOR;
            RefValid := TRUE;
        ELSE
            ErrorCode := ERR_REFERENCE;
        END_IF;
    END_IF;

    IF NOT ((Threshold > 0.0) AND (Threshold <= MAX_VALUE)) THEN
        ErrorCode := ERR_THRESHOLD;
    ELSE
        IF ErrorCode = ERR_THRESHOLD THEN
            ErrorCode := ERR_NONE;
        END_IF;
        (* At most SLICE samples of the full bank per call: bounded work. *)
        Processed := 0;
        WHILE (Processed < SLICE) AND Buf.Full[Bank] DO
            Torque := Buf.Sample[Bank, Pos];
            Release := FALSE;
            IF ABS(Torque) <= MAX_VALUE THEN
                (* Every buffer starts fresh: its first sample starts a segment and restarts ORIV. *)
                Diff(X := Torque, Boundary := Buf.Boundary[Bank, Pos] OR (Pos = 0));
                Oriv(Restart := (Pos = 0), Y := Diff.Y, Valid := Diff.Valid);
                Pos := Pos + 1;
                IF Pos = BUFFER_SIZE THEN
                    Release := TRUE;
                    Good := NOT Oriv.Fault;
                    FOR i := 0 TO ORDER - 1 DO
                        IF NOT (ABS(Oriv.Theta[i]) <= MAX_VALUE) THEN
                            Good := FALSE;
                        END_IF;
                    END_FOR;
                    IF NOT Good THEN
                        ErrorCode := ERR_NUMERIC;
                    ELSIF Oriv.Updates = 0 THEN
                        ErrorCode := ERR_NO_UPDATES;
                    ELSE
                        ErrorCode := ERR_NONE;
                        FOR i := 0 TO ORDER - 1 DO
                            Model[i] := Oriv.Theta[i];
                        END_FOR;
                        Updates := Oriv.Updates;
                        IF ModelCount < COUNT_MAX THEN
                            ModelCount := ModelCount + 1;
                        END_IF;
                        IF NOT RefValid THEN
                            (* Learning: the reference is the mean of the first REF_MODELS models. *)
                            FOR i := 0 TO ORDER - 1 DO
                                RefSum[i] := RefSum[i] + Model[i];
                            END_FOR;
                            RefCount := RefCount + 1;
                            IF RefCount = REF_MODELS THEN
                                Good := TRUE;
                                FOR i := 0 TO ORDER - 1 DO
                                    RefModel[i] := RefSum[i] / REF_MODELS_REAL;
                                    IF NOT ((ABS(RefModel[i]) > 0.0) AND (ABS(RefModel[i]) <= MAX_VALUE)) THEN
                                        Good := FALSE;
                                    END_IF;
                                END_FOR;
                                IF Good THEN
                                    RefValid := TRUE;
                                ELSE
                                    ErrorCode := ERR_REFERENCE;
                                    RefCount := 0;
                                    FOR i := 0 TO ORDER - 1 DO
                                        RefSum[i] := 0.0;
                                    END_FOR;
                                END_IF;
                            END_IF;
                            FOR i := 0 TO ORDER - 1 DO
                                Indices[i] := 0.0;
                            END_FOR;
                            Nrmse := 0.0;
                        ELSE
                            (* Monitoring: compare with the reference. *)
                            Num := 0.0;
                            Den := 0.0;
                            FOR i := 0 TO ORDER - 1 DO
                                Delta := Model[i] - RefModel[i];
                                Indices[i] := ABS(Delta) / ABS(RefModel[i]);
                                Num := Num + Delta * Delta;
                                Den := Den + RefModel[i] * RefModel[i];
                            END_FOR;
                            Nrmse := SQRT(Num / Den);
                            IF Nrmse > Threshold THEN
                                IF Above < CONFIRM THEN
                                    Above := Above + 1;
                                END_IF;
                            ELSE
                                Above := 0;
                            END_IF;
                            IF Above = CONFIRM THEN
                                Latched := TRUE;
                            END_IF;
                        END_IF;
                    END_IF;
                END_IF;
            ELSE
                (* A NaN or infinite sample: discard the buffer, the next one starts fresh. *)
                ErrorCode := ERR_SAMPLE;
                Release := TRUE;
            END_IF;
            IF Release THEN
                Buf.Full[Bank] := FALSE;
                Bank := 1 - Bank;
                Pos := 0;
            END_IF;
            Processed := Processed + 1;
        END_WHILE;
    END_IF;
ELSE
    (* Disabled: processing restarts at the first sample of the bank. *)
    Pos := 0;
    ErrorCode := ERR_NONE;
END_IF;
AckPrev := Acknowledge;
RelearnPrev := Relearn;
LoadPrev := LoadReference;

Error := Enable AND (ErrorCode <> ERR_NONE);
IF Error THEN
    ErrorID := ErrorCode;
ELSE
    ErrorID := ERR_NONE;
END_IF;
Busy := Enable AND NOT Error;
Valid := Busy AND (ModelCount > 0);
IF NOT Enable THEN
    State := STATE_DISABLED;
ELSIF RefValid THEN
    State := STATE_MONITORING;
ELSE
    State := STATE_LEARNING;
END_IF;
FOR i := 0 TO ORDER - 1 DO
    ReferenceModel[i] := RefModel[i];
END_FOR;
ReferenceValid := RefValid;
Fault := Latched;
Overruns := Buf.Overruns;
Dropped := Buf.Dropped;
