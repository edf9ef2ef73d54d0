# One image for every role of lrod; the role is the command (DESIGN.md §3):
#   lrod-coordinator --listen 0.0.0.0:7070 --data-dir /var/lib/lrod/data
#   lrod-worker --coordinator HOST:7070 --threads N
#   lrod ...            (the client, or `lrod run` on one machine)
# Build from the repository root:  docker build -f deploy/Dockerfile -t lrod:0.1.0 .

FROM debian:12 AS build
WORKDIR /src
COPY scripts/setup scripts/setup
RUN scripts/setup
COPY . .
# The release preset: -O3, no fault points (common/fault_point.h).
RUN cmake --preset release \
 && cmake --build build/release --target lrod lrod-coordinator lrod-worker

FROM debian:12-slim
# The shared libraries the three binaries load, by Debian package (tests/deploy_check.py keeps
# the list complete against the binaries' NEEDED entries).
COPY deploy/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update \
 && grep -v '^#' /tmp/runtime-packages.txt | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt
COPY --from=build /src/build/release/client/lrod \
                  /src/build/release/coordinator/lrod-coordinator \
                  /src/build/release/worker/lrod-worker /usr/local/bin/
# The store's folder exists, owned by the user, so that a new named volume mounted there (compose)
# takes that owner; Kubernetes gives its volume to the group instead (fsGroup 10001).
RUN groupadd --system --gid 10001 lrod \
 && useradd --system --uid 10001 --gid 10001 --home-dir /var/lib/lrod --create-home lrod \
 && install -d -o lrod -g lrod /var/lib/lrod/data
USER 10001
WORKDIR /var/lib/lrod
EXPOSE 7070
CMD ["lrod", "--help"]
