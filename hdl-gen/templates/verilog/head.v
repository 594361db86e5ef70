`timescale 1ns / 1ps
{% for h in header %}// {{ h }}
{% endfor %}
{%- if let Some(w) = waiver %}
// {{ w }}
/* verilator lint_off UNUSEDSIGNAL */
{%- endif %}
module {{ name }} (
{%- for p in ports %}
    {{ p }}{% if !loop.last %},{% endif %}
{%- endfor %}
);
{%- if waiver.is_some() %}
/* verilator lint_on UNUSEDSIGNAL */
{%- endif %}
