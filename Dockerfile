# The armsim image for cluster sweeps (deploy/k8s/sweep-job.yaml): the release binary and the
# bundled robots and experiments, on Debian bookworm. Rendering needs Mesa (included, CPU only).
#   docker build -t armsim:latest .
FROM rust:1-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release -p armsim-cli

FROM debian:bookworm-slim
RUN apt-get update \
 && apt-get install -y --no-install-recommends mesa-vulkan-drivers libvulkan1 libegl1 libegl-mesa0 libgl1-mesa-dri \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/target/release/armsim /usr/local/bin/armsim
COPY --from=build /src/robots /opt/armsim/robots
COPY --from=build /src/assets /opt/armsim/assets
WORKDIR /opt/armsim
ENTRYPOINT []
CMD ["armsim", "--help"]
