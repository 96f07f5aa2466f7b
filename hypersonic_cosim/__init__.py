"""hypersonic-cosim: the robust adaptive sliding controller of Xu & Mirmirani and the winged-cone hypersonic
vehicle as FMI 2.0 FMUs, an SSP master for them, Monte Carlo campaigns and a controller exporter.

Subpackages, by layer (tests/test_layers.py holds the rules):

* the FMU packages ``fmu_plant``, ``fmu_controller``, ``fmu_reference``, ``fmu_masses``,
  ``fmu_plant_native`` (each an FMU's own source, listed in :mod:`hypersonic_cosim.registry`) and
  ``fmu_runtime``, the FMI layer every pythonfmu FMU carries;
* :mod:`hypersonic_cosim.master`: the fmpy-based SSP master; it knows FMI and SSP only;
* :mod:`hypersonic_cosim.builder`: the build of the FMUs and the controller exporter;
* the applications over them: :mod:`hypersonic_cosim.closed_loop` (the paper's loop over the cores,
  metrics, figures), :mod:`hypersonic_cosim.campaign` (Monte Carlo on Dask),
  :mod:`hypersonic_cosim.interop` (other FMI hosts) and :mod:`hypersonic_cosim.cli` (the command line).
"""
__version__ = "0.2.0"
