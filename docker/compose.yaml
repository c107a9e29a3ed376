# smoothd behind Compose, from the repository root:
#   docker compose -f docker/compose.yaml up --build --scale smoothd=3
# The demo job waits until smoothd is healthy, smooths the built-in sine through it, and exits.
# Replicas publish no host port (three cannot share one); clients inside the project network
# reach them as smoothd:50051, which Compose's DNS answers with every replica's address.
# For one replica reachable from the host, add `ports: ["127.0.0.1:50051:50051"]` to smoothd
# and run it with --scale smoothd=1.
name: smoothd

# Both services run the one image; both say how to build it so that Compose never tries to
# pull "smoothd:latest" from a registry.
x-smoothd-image: &smoothd-image
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: smoothd:latest

services:
  smoothd:
    <<: *smoothd-image
    # The image's ENTRYPOINT listens on 0.0.0.0:50051; these flags come after it.
    command: ["--drain_timeout=25s", "--log_rpcs=true"]
    expose:
      - "50051"
    deploy:
      replicas: 2
      resources:
        limits:
          cpus: "1.0"
          memory: 512M
    healthcheck:
      test: ["CMD", "/usr/local/bin/smoothctl", "health", "--server", "127.0.0.1:50051",
             "--timeout", "2s"]
      interval: 10s
      timeout: 3s
      start_period: 5s
      retries: 3
    # smoothd drains for --drain_timeout after SIGTERM; give it that and a margin.
    stop_signal: SIGTERM
    stop_grace_period: 35s
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: unless-stopped

  demo:
    <<: *smoothd-image
    depends_on:
      smoothd:
        condition: service_healthy
    entrypoint: ["/usr/local/bin/smoothctl"]
    command: ["demo", "--server", "smoothd:50051", "--timeout", "30s"]
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: "no"
