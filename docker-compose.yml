# plant + runtime + hmi, one image, wired by service name; ports published on 127.0.0.1 only.
# `docker compose --profile mqtt up` adds an MQTT broker (mosquitto, docs/mqtt.md) on 127.0.0.1:1883 and
# a second Silva bench (its own plant, so no two PLCs drive one rig) whose runtime publishes its tags to
# it as Sparkplug B, with the broker's password from the mqtt-secret volume.
# The runtime's state directory (its API token) is a volume the HMI reads the token from; the
# runtime's host name is the one the HMI calls it by, so its API answers to that Host header.
services:
  plant:
    build: .
    image: plclab
    command: ["plant", "--rig", "silva2013", "--host", "0.0.0.0", "--port", "5020"]
    ports:
      - "127.0.0.1:5020:5020"

  runtime:
    build: .
    image: plclab
    command:
      - runtime
      - --project
      - ladder_programs/silva2013.toml
      - --device
      - plant=plant:5020
      - --host
      - 0.0.0.0
    hostname: runtime
    volumes:
      - runtime-state:/app/ladder_programs/silva2013.state
    depends_on: [plant]
    ports:
      - "127.0.0.1:5502:5502"
      - "127.0.0.1:8000:8000"

  hmi:
    build: .
    image: plclab
    command:
      - hmi
      - --plc
      - runtime:5502
      - --api
      - http://runtime:8000
      - --api-token-file
      - /run/plclab/runtime-state/api.token
      - --plant
      - plant:5020
      - --host
      - 0.0.0.0
      - --port
      - "8080"
    volumes:
      - runtime-state:/run/plclab/runtime-state:ro
    depends_on: [runtime]
    ports:
      - "127.0.0.1:8080:8080"

  # `docker compose --profile classroom up --scale bench=10`: ten benches, each a plant and a runtime
  # in one container (`plclab classroom --benches 1`, docs/classroom.md) on free ports of the host's
  # loopback (host network: the API answers to the address and port its clients use). Bench 3's
  # ports and token: `docker compose exec --index 3 bench cat /var/lib/plclab/classroom/benches.json`.
  bench:
    profiles: [classroom]
    build: .
    image: plclab
    command:
      - classroom
      - --benches
      - "1"
      - --names
      - bench
      - --dir
      - /var/lib/plclab/classroom
    network_mode: host
    restart: unless-stopped

  mosquitto:
    profiles: [mqtt]
    image: eclipse-mosquitto:2
    entrypoint: ["sh", "/plclab/compose-entrypoint.sh"]
    volumes:
      - ./tools/mosquitto:/plclab:ro
      - mqtt-secret:/run/plclab/mqtt
    healthcheck:
      test: ["CMD", "test", "-s", "/run/plclab/mqtt/password"]
      interval: 2s
      retries: 15
    ports:
      - "127.0.0.1:1883:1883"

  plant-mqtt:
    profiles: [mqtt]
    build: .
    image: plclab
    command: ["plant", "--rig", "silva2013", "--host", "0.0.0.0", "--port", "5020"]

  runtime-mqtt:
    profiles: [mqtt]
    build: .
    image: plclab
    command:
      - runtime
      - --project
      - ladder_programs/silva2013_mqtt.toml
      - --device
      - plant=plant-mqtt:5020
      - --mqtt
      - mosquitto:1883
    volumes:
      - mqtt-secret:/app/ladder_programs/silva2013_mqtt.state/mqtt:ro
    depends_on:
      plant-mqtt:
        condition: service_started
      mosquitto:
        condition: service_healthy  # its entrypoint has made the password the runtime reads

volumes:
  runtime-state:
  mqtt-secret:
