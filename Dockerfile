# Multi-stage build of the tetto worker.
#   docker build -t tetto .
#   docker run --rm -e DATABASE_URL=postgres://... tetto work
FROM rust:1-bookworm AS build
# cmake, g++ and libclang: the highs crate builds HiGHS from source.
RUN apt-get update \
 && apt-get install -y --no-install-recommends cmake g++ libclang-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# No --features: the test hooks (feature test-hooks) stay out of the image.
RUN cargo build --release --locked --bin tetto \
 && cp target/release/tetto /usr/local/bin/tetto

FROM debian:bookworm-slim
RUN apt-get update \
 && apt-get install -y --no-install-recommends ca-certificates \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --no-create-home tetto
COPY --from=build /usr/local/bin/tetto /usr/local/bin/tetto
USER 10001
# SIGTERM stops claiming and drains within the grace period, then exits 0.
STOPSIGNAL SIGTERM
ENTRYPOINT ["tetto"]
CMD ["work"]
