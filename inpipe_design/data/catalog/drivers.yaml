# Motor drivers (H-bridges). Bridge drop model: V_drop(I) = drop_offset + drop_resistance * I (source + sink).
fields:
  description: text
  channels: integer                     # motors one chip drives
  max_continuous_current: current       # per channel, DC (the simulation's driver_current_rms margins)
  peak_current_repetitive: current      # per channel, repetitive peak (the driver_current margins; optional: the continuous rating instead)
  peak_current_non_repetitive: current  # per channel, single short pulse (information, optional)
  max_supply_voltage: voltage
  drop_offset: voltage
  drop_resistance: resistance
  quiescent_current: current            # from the motor supply V_s, per chip, bridges enabled
  logic_current: current                # from the logic supply V_ss, per chip
entries:
  st_l298n:
    description: "STMicroelectronics L298N dual full-bridge driver (the paper's, Table I; two chips for three motors)"
    channels: {value: 2, source: "ST L298 datasheet: dual full-bridge", confirmed: true}
    max_continuous_current: {value: "2 A", source: "ST L298 datasheet, absolute maximum ratings: peak output current, DC operation 2 A per channel", confirmed: true}
    peak_current_repetitive: {value: "2.5 A", source: "ST L298 datasheet, absolute maximum ratings: repetitive peak (80 % on - 20 % off, t_on = 10 ms) 2.5 A per channel (recalled)", confirmed: false}
    peak_current_non_repetitive: {value: "3 A", source: "ST L298 datasheet, absolute maximum ratings: non-repetitive peak (t = 100 us) 3 A per channel (recalled)", confirmed: false}
    max_supply_voltage: {value: "46 V", source: "ST L298 datasheet: operating supply voltage up to 46 V", confirmed: true}
    drop_offset: {value: "1.5 V", source: "line through the L298 datasheet's maximum total drop V_CEsat(H) + V_CEsat(L): 3.2 V at 1 A, 4.9 V at 2 A (recalled, page not retrieved)", confirmed: false}
    drop_resistance: {value: "1.7 ohm", source: "slope of the same line (4.9 V - 3.2 V) / 1 A (recalled, page not retrieved)", confirmed: false}
    quiescent_current: {value: "50 mA", source: "ST L298 datasheet: quiescent supply current (pin 4), V_en = H, V_i = H, typ. 50 mA", confirmed: true}
    logic_current: {value: "24 mA", source: "ST L298 datasheet: quiescent current from V_ss, V_en = H, V_i = L, typ. 24 mA", confirmed: true}
  toshiba_tb6612fng:
    description: "Toshiba TB6612FNG dual MOSFET H-bridge (low-drop alternative, 15 V max)"
    channels: {value: 2, source: "Toshiba TB6612FNG datasheet", confirmed: false}
    max_continuous_current: {value: "1.2 A", source: "Toshiba TB6612FNG datasheet: 1.2 A average per channel (recalled)", confirmed: false}
    peak_current_repetitive: {value: "2 A", source: "Toshiba TB6612FNG datasheet: I_out(peak) 2 A for t_w = 20 ms continuous pulses (recalled)", confirmed: false}
    peak_current_non_repetitive: {value: "3.2 A", source: "Toshiba TB6612FNG datasheet: I_out(peak) 3.2 A for a 10 ms single pulse (recalled)", confirmed: false}
    max_supply_voltage: {value: "15 V", source: "Toshiba TB6612FNG datasheet: V_M up to 15 V (recalled)", confirmed: false}
    drop_offset: {value: "0 V", source: "MOSFET bridge: resistive drop only", confirmed: false}
    drop_resistance: {value: "0.5 ohm", source: "Toshiba TB6612FNG datasheet: upper + lower on-resistance, typ. (recalled)", confirmed: false}
    quiescent_current: {value: "1.1 mA", source: "Toshiba TB6612FNG datasheet: V_M supply current (recalled)", confirmed: false}
    logic_current: {value: "1.5 mA", source: "Toshiba TB6612FNG datasheet: V_cc supply current (recalled)", confirmed: false}
  st_vnh5019:
    description: "STMicroelectronics VNH5019A-E automotive MOSFET full bridge (one chip per motor; e.g. Pololu dual VNH5019 carrier)"
    channels: {value: 1, source: "ST VNH5019A-E datasheet: fully integrated H-bridge, one motor per chip", confirmed: false}
    max_continuous_current: {value: "12 A", source: "Pololu dual VNH5019 motor driver shield: 12 A continuous per channel without a heat sink (recalled)", confirmed: false}
    peak_current_repetitive: {value: "30 A", source: "ST VNH5019A-E datasheet: 30 A maximum current (recalled)", confirmed: false}
    max_supply_voltage: {value: "24 V", source: "ST VNH5019A-E datasheet: operating supply 5.5-24 V (recalled)", confirmed: false}
    drop_offset: {value: "0 V", source: "MOSFET bridge: resistive drop only", confirmed: false}
    drop_resistance: {value: "0.036 ohm", source: "ST VNH5019A-E datasheet: R_DS(on) 18 mOhm per leg typ. at 25 C, high side + low side in series (recalled)", confirmed: false}
    quiescent_current: {value: "6 mA", source: "ST VNH5019A-E datasheet: supply current in on state, typ. a few mA (recalled, rounded up)", confirmed: false}
    logic_current: {value: "1 mA", source: "assumed: the chip's logic inputs draw well under 1 mA", confirmed: false}
