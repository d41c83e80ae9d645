(* {{ comment }} *)

TYPE
{%- for t in types %}
	{{ t.name }} : STRUCT (*{{ t.doc }}*)
{%- for line in t.lines %}
		{{ line }}
{%- endfor %}
	END_STRUCT;
{%- endfor %}
END_TYPE
