{%- for d in defines %}
/* {{ d.doc }} */
#define {{ d.name }} {{ d.value }}
{%- endfor %}