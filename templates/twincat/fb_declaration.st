{{ comment }}
FUNCTION_BLOCK {{ name }}
(* {{ doc }} *)
{%- for g in groups %}
{{ g.keyword }}
{%- for line in g.lines %}
    {{ line }}
{%- endfor %}
END_VAR
{%- endfor %}
