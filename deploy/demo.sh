#!/usr/bin/env bash
# palm's main demo from a fresh clone: installs the Debian packages, builds, then runs the node set
# in realtime at 200 Hz (one process and one DDS participant per finger, on this machine): three
# simulated fingers grab an object and rotate it while a fourth finger joins and one leaves. The
# world prints the run's measures at the end; the recording and its figures go to out/demo/.
# Extra arguments go to the launcher (e.g. --dds cyclone, --dds mixed, --clock lockstep); with
# --hil every finger runs on an emulated ModBot board, on the rotation of hil_rotation.yaml (four
# fingers at any time: three hold while one regrasps). With --secure the run is secured with
# DDS-Security: a PKI is made into out/demo/pki (deploy/security/make_pki.sh; kept for later runs)
# and every node authenticates with its own identity (one vendor: Fast DDS by default, or
# --dds cyclone).
set -euo pipefail
python="${PALM_PYTHON3:-/usr/bin/python3}"  # Debian's interpreter, as the tests' (CMake's PALM_PYTHON3)
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash deploy/install-deps.sh
cmake --preset default
cmake --build --preset default
mkdir -p out/demo
scenario=demo_rotation
launcher_args=()
for a in "$@"; do
  case "$a" in
    --hil) scenario=hil_rotation; launcher_args+=("$a") ;;
    --secure)
      [ -d out/demo/pki ] || bash deploy/security/make_pki.sh out/demo/pki --fingers 8
      launcher_args+=(--security out/demo/pki) ;;
    *) launcher_args+=("$a") ;;
  esac
done
"$python" deploy/palm_launch.py --scenario "deploy/scenarios/$scenario.yaml" \
  --clock realtime --domain "${PALM_DEMO_DOMAIN:-42}" --record "out/demo/$scenario.csv" \
  --plot "out/demo/$scenario" --logs out/demo/logs "${launcher_args[@]}"
echo "figures: $(ls out/demo/*.png 2>/dev/null | tr '\n' ' ')"
