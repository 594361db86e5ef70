`timescale 1ns / 1ps
{% for h in header %}// {{ h }}
{% endfor -%}
// UNUSEDSIGNAL waived: the arithmetic wires are wider than the codes and features taken
// from them (a common width for every sum), and inputs no component reads stay ports.
/* verilator lint_off UNUSEDSIGNAL */
module {{ name }} (
{%- for p in ports %}
    {{ p }}{% if !loop.last %},{% endif %}
{%- endfor %}
);
{% for n in body.notes %}
    // {{ n }}
{%- endfor %}
{% for r in body.regs %}
    {{ r }}
{%- endfor %}
{%- for rom in body.roms %}

    {{ rom.0 }}
    integer {{ rom.1 }};
    initial begin
{%- for i in rom.2 %}
        {{ i }}
{%- endfor %}
    end
{%- endfor %}
{% for w in body.wires %}
    {{ w }}
{%- endfor %}
{% for a in body.assigns %}
    assign {{ a.0 }} = {{ a.1 }};
{%- endfor %}

    always @(posedge dcs_clk) begin
        if (dcs_rst) begin
{%- for a in body.reset %}
            {{ a.0 }} <= {{ a.1 }};
{%- endfor %}
        end else if (dcs_tick) begin
{%- for a in body.next %}
            {{ a.0 }} <= {{ a.1 }};
{%- endfor %}
        end
    end

    // The table read: at every enabled edge, the word of the next features.
    always @(posedge dcs_clk) begin
        if (dcs_tick) begin
{%- for a in body.reads %}
            {{ a.0 }} <= {{ a.1 }};
{%- endfor %}
        end
    end
endmodule
/* verilator lint_on UNUSEDSIGNAL */
