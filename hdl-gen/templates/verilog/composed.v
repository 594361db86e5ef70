{% include "verilog/head.v" %}
{% for n in body.notes %}
    // {{ n }}
{%- endfor %}
{% for r in body.base.regs %}
    reg  [{{ r.msb }}:0] {{ r.name }};
{%- endfor %}
{%- for r in body.base.oregs %}
    reg  [{{ r.msb }}:0] {{ r.name }};
{%- endfor %}
{%- for rom in body.roms %}

    // {{ rom.comment }}
    {{ rom.decl }};
{%- if let Some(d) = rom.rows_decl %}
    {{ d }};
{%- endif %}
{%- if let Some(v) = rom.var %}
    integer {{ v }};
{%- endif %}
    initial begin
{%- for i in rom.init %}
        {{ i }}
{%- endfor %}
    end
{%- endfor %}
{% for w in body.wires %}
    wire {{ w }};
{%- endfor %}
{% for a in body.assigns %}
    assign {{ a.0 }} = {{ a.1 }};
{%- endfor %}
{% for a in body.base.assigns %}
    assign {{ a.0 }} = {{ a.1 }};
{%- endfor %}
{%- if !body.base.regs.is_empty() %}

    always @(posedge dcs_clk) begin
        if (dcs_rst) begin
{%- for r in body.base.regs %}
            {{ r.name }} <= {{ r.reset }};
{%- endfor %}
        end else if (dcs_tick) begin
{%- for a in body.base.next %}
            {{ a.0 }} <= {{ a.1 }};
{%- endfor %}
        end
    end
{%- endif %}
{%- if !body.base.olatch.is_empty() %}

    always @(posedge dcs_clk) begin
{%- for a in body.base.olatch %}
        {{ a.0 }} <= {{ a.1 }};
{%- endfor %}
    end
{%- endif %}
endmodule
