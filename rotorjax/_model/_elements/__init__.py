"""Force elements: nonlinear forces at the nodes of a linear structure (`FERotor`).

- `_base.py`: the interface, `AbstractElement`;
- `_rub.py`: `Rub` (a contact law against a rigid or flexible `Stator`);
- `_bearing.py`: `JournalBearing` (the short-bearing oil film) and its linearisation;
- `_checks.py`: the checks of real inputs the elements and the rotor share.
"""
