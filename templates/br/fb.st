(* {{ comment }} *)
(* {{ doc }} *)
FUNCTION_BLOCK {{ name }}
{{ body }}
END_FUNCTION_BLOCK
