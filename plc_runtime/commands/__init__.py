"""The `plclab` subcommands of the runtime, one module each named after what it registers.

Each has `register(subparsers)`; `plc_runtime.cli` wires them with those of hmi_web and plant_sim.
"""
