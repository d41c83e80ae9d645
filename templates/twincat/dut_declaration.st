(* {{ comment }} *)
(* {{ doc }} *)
TYPE {{ name }} :
STRUCT
{%- for line in lines %}
    {{ line }}
{%- endfor %}
END_STRUCT
END_TYPE
