/*
{%- for h in header %}
 * {{ h }}
{%- endfor %}
 */
#ifndef {{ guard }}
#define {{ guard }}

#include <stdint.h>
{% for s in structs %}
/* {{ s.doc }} */
typedef struct {{ s.name }} {
{%- for f in s.fields %}
    {{ f }};
{%- endfor %}
} {{ s.name }};
{% endfor %}
{%- for p in protos %}
/* {{ p.0 }} */
{{ p.1 }};
{% endfor %}
#endif /* {{ guard }} */
