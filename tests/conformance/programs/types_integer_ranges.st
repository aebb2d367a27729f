(* Table 10: the integer types' ranges; an operation wraps at its type's width (two's complement).
   expect: s = -128; us = 0; i = -32768; ui = 0; d = -2147483648; ud = 0;
           l = -9223372036854775808; ul = 0; smin = -128; imax = 32767 *)
PROGRAM P
VAR
  s : SINT := 127; us : USINT := 255; i : INT := 32767; ui : UINT := 65535;
  d : DINT := 2147483647; ud : UDINT := 4294967295;
  l : LINT := 9223372036854775807; ul : ULINT := 18446744073709551615;
  smin : SINT := -128; imax : INT := 32767;
END_VAR
s := s + 1; us := us + 1; i := i + 1; ui := ui + 1; d := d + 1; ud := ud + 1; l := l + 1; ul := ul + 1;
END_PROGRAM
