# airspring-id HTTP service: docker build -t airspring-id . && docker run -p 8000:8000 airspring-id
ARG PYTHON_IMAGE=python:3.11.13-slim-bookworm

# --- build: a virtual environment with the dependencies, then the project ---------------
FROM ${PYTHON_IMAGE} AS build
ENV PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PYTHONDONTWRITEBYTECODE=1 \
    NUMBA_CACHE_DIR=/opt/numba-cache
RUN python -m venv /opt/venv
ENV PATH="/opt/venv/bin:$PATH"
WORKDIR /src

# Dependencies in a layer of their own: it is rebuilt only when pyproject.toml changes.
COPY pyproject.toml ./
RUN python -c "import tomllib; deps = tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']; open('/tmp/requirements.txt', 'w').write('\n'.join(deps) + '\n')" \
    && pip install --no-cache-dir --requirement /tmp/requirements.txt

COPY README.md ./
COPY model/ model/
COPY fitting/ fitting/
COPY service/ service/
# Compile the fit's kernels into the numba cache now, not on the first request: the
# installed copy (-P: not the sources in this folder, whose cache would not be found).
RUN pip install --no-cache-dir --no-deps . \
    && python -P -c "import fitting.kernels as k; k.compile_all()"

# --- runtime: the environment only, run by an unprivileged user --------------------------
FROM ${PYTHON_IMAGE} AS runtime
ENV PATH="/opt/venv/bin:$PATH" \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    MPLCONFIGDIR=/tmp/matplotlib \
    NUMBA_CACHE_DIR=/opt/numba-cache \
    XDG_DATA_HOME=/data \
    AIRSPRING_PORT=8000
RUN groupadd --system --gid 10001 airspring \
    && useradd --system --uid 10001 --gid airspring --no-create-home --shell /usr/sbin/nologin airspring \
    && mkdir /data && chown 10001:10001 /data
# The default store (SQLite, /data/airspring-id/airspring.db) outlives the container on a
# volume; AIRSPRING_DATABASE_URL=postgresql+psycopg://... keeps it in PostgreSQL instead.
VOLUME ["/data"]
COPY --from=build /opt/venv /opt/venv
COPY --from=build --chown=10001:10001 /opt/numba-cache /opt/numba-cache
USER 10001:10001
# The port is AIRSPRING_PORT (`docker run -e AIRSPRING_PORT=9000 -p 9000:9000 ...`), read
# by `airspring serve` and by the health check alike.
EXPOSE 8000
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["python", "-c", "import os, sys, urllib.request; url = 'http://127.0.0.1:%s/healthz' % os.environ.get('AIRSPRING_PORT', '8000'); sys.exit(0 if urllib.request.urlopen(url, timeout=4).status == 200 else 1)"]
ENTRYPOINT ["airspring"]
CMD ["serve", "--host", "0.0.0.0"]
