# smoothd behind Compose, from the repository root:
#   docker compose -f docker/compose.yaml up --build --scale smoothd=3
# The demo job waits until smoothd is healthy, smooths the built-in sine through it, and exits.
# Replicas publish no host port (three cannot share one); clients inside the project network
# reach them as smoothd:50051, which Compose's DNS answers with every replica's address.
# For one replica reachable from the host, add `ports: ["127.0.0.1:50051:50051"]` to smoothd
# and run it with --scale smoothd=1.
name: smoothd

# Both services run the one image; both say how to build it so that Compose builds it rather
# than pulling it from a registry. The tag is the project's version (CMakeLists.txt
# project(VERSION)), as in docker/k8s.
x-smoothd-image: &smoothd-image
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: smoothd:0.1.0

services:
  smoothd:
    <<: *smoothd-image
    # The image's ENTRYPOINT listens on 0.0.0.0:50051; these flags come after it. No
    # --memory_budget: smoothd takes 70% of its cgroup's memory limit, the 2G below (1.4 GiB;
    # what the calls reserve from, gRPC's buffers included). Prometheus text on
    # smoothd:9090/metrics inside the project network. A GOAWAY every 5 minutes makes clients
    # re-resolve `smoothd` and reach replicas added by --scale (docs/operations.md).
    command: ["--drain_timeout=25s", "--log_rpcs=true", "--metrics_listen=0.0.0.0:9090",
              "--max_connection_age=5m", "--max_connection_age_grace=30m"]
    expose:
      - "50051"
      - "9090"
    deploy:
      replicas: 2
      resources:
        limits:
          cpus: "1.0"
          memory: 2G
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
