{% for h in header %}-- {{ h }}
{% endfor -%}
library ieee;
use ieee.std_logic_1164.all;

entity {{ name }} is
    port (
{%- for p in ports %}
        {{ p }}{% if !loop.last %};{% endif %}
{%- endfor %}
    );
end entity {{ name }};

architecture rtl of {{ name }} is
{%- for r in regs %}
    signal {{ r.name }} : std_logic_vector({{ r.msb }} downto 0);
{%- endfor %}
{%- for r in oregs %}
    signal {{ r.name }} : std_logic_vector({{ r.msb }} downto 0);
{%- endfor %}
{%- for w in wires %}
    signal {{ w }} : std_logic;
{%- endfor %}
begin
{%- for m in muxes %}
    {{ m.name }} <= {{ m.hi }} when {{ m.sel }} = '1' else {{ m.lo }};
{%- endfor %}
{%- for a in assigns %}
    {{ a.0 }} <= {{ a.1 }};
{%- endfor %}
{%- if !regs.is_empty() %}

    dcs_state : process (dcs_clk)
    begin
        if rising_edge(dcs_clk) then
            if dcs_rst = '1' then
{%- for r in regs %}
                {{ r.name }} <= {{ r.reset }};
{%- endfor %}
            elsif dcs_tick = '1' then
{%- for a in next %}
                {{ a.0 }} <= {{ a.1 }};
{%- endfor %}
            end if;
        end if;
    end process dcs_state;
{%- endif %}
{%- if !olatch.is_empty() %}

    dcs_outputs : process (dcs_clk)
    begin
        if rising_edge(dcs_clk) then
{%- for a in olatch %}
            {{ a.0 }} <= {{ a.1 }};
{%- endfor %}
        end if;
    end process dcs_outputs;
{%- endif %}
end architecture rtl;
