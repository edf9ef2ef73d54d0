#!/usr/bin/python3
"""Checks deploy/ against the binaries of a build (DESIGN.md §3), so that the image and the
manifests do not drift from the code that nobody can run here (no container engine, no
cluster):

- compose.yaml and k8s/*.yaml parse, and kustomization.yaml lists every manifest;
- every command they run is one of the image's binaries, with options its --help lists;
- the coordinator listens on the port that its Service, probes, healthcheck and the workers
  use, and keeps its store on the persistent volume;
- the coordinator's grace period on SIGTERM exceeds its --grace-seconds;
- the Dockerfile copies the three binaries from where the build puts them, and its user and
  the project's version are those of the manifests;
- runtime-packages.txt names packages that exist and holds the one of every library the
  binaries load (read from this build; the release build links the same libraries).

Usage: deploy_check.py SOURCE_DIR BUILD_DIR. Prints one line per problem; exit 1 if any.
"""

import json
import re
import subprocess
import sys
from pathlib import Path

import yaml

BINARIES = {"lrod": "client/lrod", "lrod-coordinator": "coordinator/lrod-coordinator",
            "lrod-worker": "worker/lrod-worker"}
IN_BASE_IMAGE = {"libc6", "libgcc-s1", "libstdc++6"}  # debian:12-slim has them

problems = []


def problem(where, what):
    problems.append(f"{where}: {what}")


def help_options(build, command):
    """The --options that `command` (binary plus subcommands) lists in its --help."""
    binary = build / BINARIES[command[0]]
    out = subprocess.run([str(binary), *command[1:], "--help"], capture_output=True, text=True, check=False)
    if out.returncode != 0:
        return None
    # CLI11 lists each option at the start of a line: "  --listen TEXT=..." or "  -h,--help".
    return set(re.findall(r"^\s+(?:-\w,)?(--[a-z][a-z0-9-]*)", out.stdout, re.M))


def check_command(where, command, build):
    """`command` is an image binary (and, for lrod, a subcommand) with options it knows."""
    if not command or command[0] not in BINARIES:
        problem(where, f"runs {command[:1]}, not one of {sorted(BINARIES)}")
        return {}
    prefix = command[:2] if command[0] == "lrod" else command[:1]
    known = help_options(build, prefix)
    if known is None:
        problem(where, f"`{' '.join(prefix)} --help` failed")
        return {}
    options = {}
    rest = command[len(prefix):]
    for i, word in enumerate(rest):
        if word.startswith("--"):
            if word not in known:
                problem(where, f"{' '.join(prefix)} has no option {word}")
            options[word] = rest[i + 1] if i + 1 < len(rest) and not rest[i + 1].startswith("--") else ""
    return options


def port_of(address):
    return int(address.rsplit(":", 1)[1])


def check_listens_outside(where, address):
    """A --listen that workers in other containers can reach: all interfaces, not loopback."""
    if address.rsplit(":", 1)[0] not in ("0.0.0.0", "[::]"):
        problem(where, f"--listen {address} is not reachable from other containers (use 0.0.0.0)")


def seconds(duration):
    """A compose duration such as "120s" or "2m", in seconds."""
    match = re.fullmatch(r"(\d+)(s|m)", str(duration))
    return int(match.group(1)) * (60 if match.group(2) == "m" else 1) if match else 0


def main(source, build):
    deploy = source / "deploy"

    # compose.yaml
    compose = yaml.safe_load((deploy / "compose.yaml").read_text())
    services = compose["services"]
    coordinator = check_command("compose coordinator", services["coordinator"]["command"], build)
    worker = check_command("compose worker", services["worker"]["command"], build)
    check_listens_outside("compose coordinator", coordinator.get("--listen", ""))
    listen = port_of(coordinator.get("--listen", ":0"))
    if seconds(services["coordinator"].get("stop_grace_period")) <= float(coordinator.get("--grace-seconds", "10")):
        problem("compose coordinator", "stop_grace_period does not exceed --grace-seconds")
    if f"{listen}:{listen}" not in services["coordinator"].get("ports", []):
        problem("compose coordinator", f"does not publish its --listen port {listen}")
    if worker.get("--coordinator") != f"coordinator:{listen}":
        problem("compose worker", f"--coordinator {worker.get('--coordinator')} is not coordinator:{listen}")
    health = services["coordinator"]["healthcheck"]["test"]
    health_options = check_command("compose healthcheck", health[1:], build)
    if port_of(health_options.get("--coordinator", ":0")) != listen:
        problem("compose healthcheck", "asks another port than --listen")
    targets = [v.split(":", 1)[1] for v in services["coordinator"].get("volumes", [])]
    if not any(coordinator.get("--data-dir", "").startswith(t) for t in targets):
        problem("compose coordinator", f"--data-dir {coordinator.get('--data-dir')} is on no volume {targets}")

    # k8s
    k8s = deploy / "k8s"
    kustomization = yaml.safe_load((k8s / "kustomization.yaml").read_text())
    manifests = sorted(p.name for p in k8s.glob("*.yaml") if p.name != "kustomization.yaml")
    if sorted(kustomization["resources"]) != manifests:
        problem("k8s/kustomization.yaml", f"resources {kustomization['resources']} are not {manifests}")
    documents = [d for name in manifests for d in yaml.safe_load_all((k8s / name).read_text()) if d]
    by_kind = {(d["kind"], d["metadata"]["name"]): d for d in documents}
    statefulset = by_kind[("StatefulSet", "lrod-coordinator")]
    service = by_kind[("Service", "lrod-coordinator")]
    deployment = by_kind[("Deployment", "lrod-worker")]
    pod = statefulset["spec"]["template"]["spec"]
    container = pod["containers"][0]
    k8s_coordinator = check_command("k8s coordinator", container["command"], build)
    check_listens_outside("k8s coordinator", k8s_coordinator.get("--listen", ""))
    k8s_listen = port_of(k8s_coordinator.get("--listen", ":0"))
    container_ports = {p["name"]: p["containerPort"] for p in container["ports"]}
    if container_ports.get("grpc") != k8s_listen:
        problem("k8s coordinator", f"containerPort grpc {container_ports.get('grpc')} is not --listen {k8s_listen}")
    for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
        if container[probe]["grpc"]["port"] != k8s_listen:
            problem("k8s coordinator", f"{probe} asks another port than --listen")
    service_port = service["spec"]["ports"][0]
    if service_port["targetPort"] not in ("grpc", k8s_listen):
        problem("k8s Service", f"targetPort {service_port['targetPort']} is not the coordinator's")
    if service["spec"]["selector"] != statefulset["spec"]["template"]["metadata"]["labels"]:
        problem("k8s Service", "does not select the coordinator's pods")
    mounts = [m["mountPath"] for m in container["volumeMounts"]]
    claims = [c["metadata"]["name"] for c in statefulset["spec"]["volumeClaimTemplates"]]
    if not any(k8s_coordinator.get("--data-dir", "").startswith(m) for m in mounts):
        problem("k8s coordinator", f"--data-dir is on no volume mount {mounts}")
    if [m["name"] for m in container["volumeMounts"]] != claims:
        problem("k8s coordinator", "its volume mounts are not its volume claim templates")
    if pod["terminationGracePeriodSeconds"] <= float(k8s_coordinator.get("--grace-seconds", "10")):
        problem("k8s coordinator", "terminationGracePeriodSeconds does not exceed --grace-seconds")
    worker_container = deployment["spec"]["template"]["spec"]["containers"][0]
    k8s_worker = check_command("k8s worker", worker_container["command"], build)
    expected = f"{service['metadata']['name']}:{service_port['port']}"
    if k8s_worker.get("--coordinator") != expected:
        problem("k8s worker", f"--coordinator {k8s_worker.get('--coordinator')} is not the Service {expected}")

    # Dockerfile: it builds the three targets with the release preset and copies them from where
    # that preset puts them (the build layout under the preset's folder is this build's).
    dockerfile = (deploy / "Dockerfile").read_text()
    instructions = re.sub(r"\\\n\s*", " ", "\n".join(l for l in dockerfile.splitlines() if not l.startswith("#")))
    presets = json.loads((source / "CMakePresets.json").read_text())["configurePresets"]
    release_dir = next(p["binaryDir"] for p in presets if p["name"] == "release").replace("${sourceDir}", "/src")
    built = re.search(r"cmake --build (\S+) --target ([\w -]+?)(?:$| &&)", instructions, re.M)
    if built is None or built.group(1) != release_dir.removeprefix("/src/"):
        problem("Dockerfile", f"does not build into the release preset's {release_dir}")
    elif set(built.group(2).split()) != set(BINARIES):
        problem("Dockerfile", f"builds {built.group(2).split()}, not {sorted(BINARIES)}")
    copied = re.findall(r"^COPY --from=build (.+) (\S+)$", instructions, re.M)
    sources = set(copied[0][0].split()) if copied else set()
    for name, path in BINARIES.items():
        if f"{release_dir}/{path}" not in sources:
            problem("Dockerfile", f"does not copy {name} from {release_dir}/{path}")

    # The user the image runs as, and the version it is tagged with everywhere.
    user = re.search(r"^USER (\d+)$", dockerfile, re.M)
    for name, spec in (("coordinator", pod), ("worker", deployment["spec"]["template"]["spec"])):
        if user is None or spec["securityContext"]["runAsUser"] != int(user.group(1)):
            problem(f"k8s {name}", "runAsUser is not the Dockerfile's USER")
    version = re.search(r"project\(lrod VERSION ([0-9.]+)", (source / "CMakeLists.txt").read_text()).group(1)
    images = {services["coordinator"]["image"], services["worker"]["image"], container["image"],
              worker_container["image"], f"lrod:{kustomization['images'][0]['newTag']}"}
    if images != {f"lrod:{version}"}:
        problem("deploy", f"images {sorted(images)} are not lrod:{version} (CMakeLists.txt's version)")

    # runtime-packages.txt: the package of every NEEDED library.
    listed = {line.strip() for line in (deploy / "runtime-packages.txt").read_text().splitlines()
              if line.strip() and not line.startswith("#")}
    # Each listed name is a package (this machine has them all: the -dev packages depend on them).
    known = subprocess.run(["dpkg-query", "-W", "-f", "${Package}\n", *sorted(listed)], capture_output=True,
                           text=True, check=False).stdout.split()
    for name in sorted(listed - set(known)):
        problem("runtime-packages.txt", f"{name} is no Debian package installed here")
    needed, location_of = {}, {}  # library -> a binary that loads it; library -> its path here
    for path in BINARIES.values():
        dynamic = subprocess.run(["readelf", "-d", str(build / path)], capture_output=True, text=True, check=True)
        for name in re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", dynamic.stdout):
            needed.setdefault(name, path)
        resolved = subprocess.run(["ldd", str(build / path)], capture_output=True, text=True, check=True)
        location_of.update(re.findall(r"^\s*(\S+) => (\S+)", resolved.stdout, re.M))
    needed.pop("ld-linux-x86-64.so.2", None)  # the loader, in libc6
    # dpkg knows a library by the path its package installed: /lib/... or /usr/lib/... (Debian 12
    # merged /lib into /usr/lib), so both spellings are asked, in one call.
    def spellings(location):
        real = str(Path(location).resolve())
        return {location, real, real.removeprefix("/usr"), "/usr" + location if not location.startswith("/usr") else location}
    asked = sorted({s for name in needed if name in location_of for s in spellings(location_of[name])})
    owners = subprocess.run(["dpkg", "-S", *asked], capture_output=True, text=True, check=False).stdout
    package_of = {}
    for line in owners.splitlines():
        package, _, file = line.partition(": ")
        package_of[file.strip()] = package.split(":", 1)[0]
    for name, path in sorted(needed.items()):
        if name not in location_of:
            problem("runtime-packages.txt", f"ldd did not resolve {name} ({path} loads it)")
            continue
        packages = {package_of[s] for s in spellings(location_of[name]) if s in package_of}
        if not packages:
            problem("runtime-packages.txt", f"no Debian package owns {location_of[name]} ({name})")
        elif not packages & (listed | IN_BASE_IMAGE):
            problem("runtime-packages.txt", f"lacks {', '.join(sorted(packages))}, which has {name} ({path} loads it)")

    for line in problems:
        print(line)
    return 1 if problems else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print(__doc__)
        sys.exit(2)
    sys.exit(main(Path(sys.argv[1]), Path(sys.argv[2])))
