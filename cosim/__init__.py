"""An fmpy-based co-simulation master for FMI 2.0 co-simulation FMUs wired by SSP 1.0.

It knows FMI and SSP only, never the model cores. Modules by concern:
``ssd`` (read and check a system description), ``units`` (SSP unit
conversion), ``schedule`` (the order values travel in within a step),
``master`` (initialization and the fixed-step loop), ``results`` (CSV
streaming), ``cli`` (the ``hypersonic-cosim`` command) and ``figure`` (the
paper's Figure 1 from a results file).
"""
