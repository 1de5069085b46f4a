# airspring-id for a test lab: N service replicas on one PostgreSQL, fits run on a Dask
# cluster. docs/operations.md, "A deployment", says what each part needs.
#
#   docker build -t airspring-id .
#   AIRSPRING_API_KEYS=change-me docker compose -f deploy/compose.yaml up --scale airspring=2
#
# tests/test_deploy.py checks this file against the code (settings, commands, ports).
name: airspring

services:
  postgres:
    image: postgres:15
    environment:
      POSTGRES_USER: airspring
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-airspring}
      POSTGRES_DB: airspring
    volumes:
      - postgres:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "airspring", "-d", "airspring"]
      interval: 5s
      timeout: 3s
      retries: 10

  dask-scheduler:
    image: airspring-id
    entrypoint: ["dask", "scheduler", "--host", "0.0.0.0", "--port", "8786", "--no-dashboard"]
    healthcheck:
      disable: true  # the image's own checks the HTTP service, which this is not

  dask-worker:
    # The same image: a worker runs the package's fits and needs its numba cache.
    image: airspring-id
    entrypoint: ["dask", "worker", "tcp://dask-scheduler:8786", "--nworkers", "2", "--nthreads", "1"]
    environment:
      # a fit's progress is written to the store by the worker that runs it
      AIRSPRING_DATABASE_URL: postgresql+psycopg://airspring:${POSTGRES_PASSWORD:-airspring}@postgres:5432/airspring
    depends_on: [dask-scheduler, postgres]
    healthcheck:
      disable: true
    deploy:
      replicas: 2

  airspring:
    image: airspring-id
    command: ["serve", "--host", "0.0.0.0"]
    environment:
      AIRSPRING_DATABASE_URL: postgresql+psycopg://airspring:${POSTGRES_PASSWORD:-airspring}@postgres:5432/airspring
      AIRSPRING_EXECUTOR: dask://dask-scheduler:8786
      AIRSPRING_API_KEYS: ${AIRSPRING_API_KEYS:?set AIRSPRING_API_KEYS}
      AIRSPRING_WORKERS: "2"
      AIRSPRING_RETENTION_DAYS: "365"
    ports:
      - "8000"
    depends_on:
      postgres:
        condition: service_healthy
      dask-scheduler:
        condition: service_started

volumes:
  postgres:
