"""Build-time tooling: turns the FMU packages into validated FMUs.

Never shipped inside an FMU: the FMUs carry only their own package and
pythonfmu's runtime. This is the one place where pythonfmu's generated model
description is completed (units, ranges, model structure) for every FMU.
"""
