# The tomp image: the `tomp` binary on the PATH and the robots and scenarios in /opt/tomp/fixtures
# (also the working directory, so `tomp generate --scenario fixtures/scenarios/fixed.toml` works).
# Build and push with deploy/build.sh; deploy/k8s-generate.yaml runs it as an Indexed Job.

# Both stages on Debian 12 (bookworm), so the binary finds the glibc it was linked against.
FROM rust:1.95-bookworm AS build
WORKDIR /src
# Only what the build reads (the workspace members and the fixtures that the CLI embeds).
COPY Cargo.toml Cargo.lock ./
COPY crates crates
COPY benches benches
COPY fixtures fixtures
COPY deploy/build-tomp.sh deploy/build-tomp.sh
# The same script .ci/run runs: cargo build --release --locked -p tomp-cli, staged in /stage.
RUN deploy/build-tomp.sh /stage

FROM debian:bookworm-slim
COPY --from=build /stage/bin/tomp /usr/local/bin/tomp
COPY --from=build /stage/fixtures /opt/tomp/fixtures
WORKDIR /opt/tomp
CMD ["tomp", "--help"]
