# A local cluster: one coordinator over a named volume and two workers.
#   docker compose -f deploy/compose.yaml up -d --build
#   lrod ingest --coordinator 127.0.0.1:7070 --stream kitchen 'sim:kitchen?minutes=2&seed=1'
#   lrod submit --coordinator 127.0.0.1:7070 --streams kitchen
#   docker compose -f deploy/compose.yaml up -d --scale worker=4     # more workers
name: lrod
services:
  coordinator:
    image: lrod:0.1.0
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    command: ["lrod-coordinator", "--listen", "0.0.0.0:7070", "--data-dir", "/var/lib/lrod/data",
              "--grace-seconds", "10"]
    ports: ["7070:7070"]
    volumes: ["lrod-data:/var/lib/lrod/data"]
    # Answers `lrod jobs` once its store is open and its gRPC service is up.
    healthcheck:
      test: ["CMD", "lrod", "jobs", "--coordinator", "127.0.0.1:7070", "--timeout", "3"]
      interval: 10s
      timeout: 5s
      retries: 3
      start_period: 30s
    # SIGTERM: stop leasing, finish the calls in flight (--grace-seconds), flush, let a global
    # step in progress end, exit 0. Killed past this period, the step runs again after a restart.
    stop_grace_period: 120s
    restart: unless-stopped
  worker:
    image: lrod:0.1.0
    command: ["lrod-worker", "--coordinator", "coordinator:7070", "--threads", "2"]
    depends_on:
      coordinator:
        condition: service_healthy
    deploy:
      replicas: 2
    # SIGTERM: finish the tasks in hand, then exit; a task is one sequence (seconds to a minute).
    stop_grace_period: 300s
    restart: unless-stopped
volumes:
  lrod-data: {}
