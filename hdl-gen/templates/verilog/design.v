{% include "verilog/head.v" %}
{% for r in body.regs %}
    reg  [{{ r.msb }}:0] {{ r.name }};
{%- endfor %}
{%- for r in body.oregs %}
    reg  [{{ r.msb }}:0] {{ r.name }};
{%- endfor %}
{%- for w in body.wires %}
    wire {{ w }};
{%- endfor %}
{% for m in body.muxes %}
    assign {{ m.name }} = {{ m.sel }} ? {{ m.hi }} : {{ m.lo }};
{%- endfor %}
{% for a in body.assigns %}
    assign {{ a.0 }} = {{ a.1 }};
{%- endfor %}
{%- if !body.regs.is_empty() %}

    always @(posedge dcs_clk) begin
        if (dcs_rst) begin
{%- for r in body.regs %}
            {{ r.name }} <= {{ r.reset }};
{%- endfor %}
        end else if (dcs_tick) begin
{%- for a in body.next %}
            {{ a.0 }} <= {{ a.1 }};
{%- endfor %}
        end
    end
{%- endif %}
{%- if !body.olatch.is_empty() %}

    always @(posedge dcs_clk) begin
{%- for a in body.olatch %}
        {{ a.0 }} <= {{ a.1 }};
{%- endfor %}
    end
{%- endif %}
endmodule
