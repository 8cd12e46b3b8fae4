#!/usr/bin/env bash
# Idempotent setup for a fresh Debian 12 machine: LIGGGHTS (+ OpenMPI) from apt, a virtual
# environment in .venv with granflow (editable), snakemake 9.x and the test tools.
# A second run installs nothing that is already there.
# GRANFLOW_EXTRAS adds optional extras of pyproject.toml, comma-separated, e.g.
# `GRANFLOW_EXTRAS=slurm bash setup.sh` for the SLURM executor plugin (profiles/slurm).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"

need_apt=()
command -v liggghts >/dev/null 2>&1 || need_apt+=(liggghts)
command -v mpirun >/dev/null 2>&1 || need_apt+=(openmpi-bin)
python3 -c 'import venv, ensurepip' >/dev/null 2>&1 || need_apt+=(python3-venv)
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "setup: installing with apt: ${need_apt[*]}"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need_apt[@]}"
else
  echo "setup: liggghts and mpirun already installed"
fi

if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv"
  python3 -m venv .venv
fi
stamp=.venv/.granflow-installed   # its line "extras=a,b" lists the extras installed
wanted="workflow,test${GRANFLOW_EXTRAS:+,$GRANFLOW_EXTRAS}"
had=""
[ -f "$stamp" ] && had="$(sed -n 's/^extras=//p' "$stamp")"
[ -f "$stamp" ] && [ -z "$had" ] && had="workflow,test"   # a stamp from before extras
extras="$(echo "$had,$wanted" | tr -d ' ' | tr ',' '\n' | awk 'NF' | sort -u | paste -sd, -)"
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ] || [ "$extras" != "$(echo "$had" \
     | tr ',' '\n' | awk 'NF' | sort -u | paste -sd, -)" ]; then
  echo "setup: installing granflow [$extras] and its packages into .venv"
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -e ".[$extras]"
  echo "extras=$extras" > "$stamp"
else
  echo "setup: .venv is up to date"
fi
