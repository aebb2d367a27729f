# One image for the plclab services; docker-compose.yml picks the subcommand.
FROM python:3.11-slim
WORKDIR /app
COPY pyproject.toml README.md LICENSE ./
COPY plc_runtime ./plc_runtime
COPY modbus_server ./modbus_server
COPY plant_sim ./plant_sim
COPY hmi_web ./hmi_web
COPY design ./design
RUN pip install --no-cache-dir '.[mqtt]'  # the MQTT publisher of the compose mqtt profile
COPY ladder_programs ./ladder_programs
ENTRYPOINT ["plclab"]
