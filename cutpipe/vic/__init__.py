"""Variable-impedance cutting skills after Wu & Billard (docs/variable-impedance.md)."""
