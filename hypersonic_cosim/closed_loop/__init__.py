"""The paper's closed loop run directly over the model cores (no FMI): scenario and loop.

The reference against which the FMU co-simulation is checked, and the only
place where the controller can be handed the plant's true f and B (the
known-model baseline).
"""
