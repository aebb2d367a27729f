"""The Modbus TCP server both plclab servers share: the plant's field device and the runtime's tag server.

`protocol` is the Modbus Application Protocol (v1.1b3) as these servers answer it: MBAP framing,
the checks of each function code, the answers; `server` runs it over pymodbus's TCP transport with
the connection limit, the idle timeout and rate-limited one-line logging. A server supplies only
its `Backend` (reads and writes of the four tables). This package imports nothing of plclab.
"""
