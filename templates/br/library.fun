{{ header }}
{%- for b in blocks %}

FUNCTION_BLOCK {{ b.name }} (*{{ b.doc }}*)
{%- for g in b.groups %}
	{{ g.keyword }}
{%- for line in g.lines %}
		{{ line }}
{%- endfor %}
	END_VAR
{%- endfor %}
END_FUNCTION_BLOCK
{%- endfor %}
