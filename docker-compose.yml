# A PostGIS and any number of workers:
#   docker compose up -d db && docker compose run --rm migrate
#   docker compose up --scale worker=8
# Load data with the same image, e.g.
#   docker compose run --rm -v "$PWD/data:/data:ro" migrate import footprints /data/footprints.gpkg
services:
  db:
    image: postgis/postgis:15-3.4
    environment:
      POSTGRES_DB: tetto
      POSTGRES_USER: tetto
      POSTGRES_PASSWORD: tetto
    ports:
      - "5432:5432"
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U tetto -d tetto"]
      interval: 2s
      timeout: 3s
      retries: 30

  migrate:
    build: .
    image: tetto:latest
    command: ["db", "migrate", "--srid", "28992"]
    environment:
      DATABASE_URL: postgres://tetto:tetto@db:5432/tetto
    depends_on:
      db:
        condition: service_healthy

  worker:
    image: tetto:latest
    command: ["work", "--threads", "2"]
    environment:
      DATABASE_URL: postgres://tetto:tetto@db:5432/tetto
      RUST_LOG: info
    depends_on:
      migrate:
        condition: service_completed_successfully
    restart: unless-stopped
    # Matches the worker's drain: it finishes or releases what it holds, then exits 0.
    stop_grace_period: 60s

volumes:
  pgdata:
