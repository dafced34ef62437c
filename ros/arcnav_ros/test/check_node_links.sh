#!/usr/bin/env bash
# The node that flies a real vehicle links no simulator, scene, Embree or Assimp code
# (docs/ros.md): no such shared library among its dependencies, direct or transitive (ldd; the
# arcnav libraries are shared in a catkin-style build, static otherwise), and no such arcnav
# symbol defined in the binary. The bridge, which is the simulator, must show them (so the
# check can fail).
#   check_node_links.sh <arcnav_node> <arcnav_sim_bridge>
set -uo pipefail
node=$1
bridge=$2
forbidden_libs='libembree[^ ]*|libassimp[^ ]*|libarcnav_sim[^ ]*|libarcnav_scene[^ ]*'
forbidden_symbols='arcnav::(Scene|DepthCamera|Simulator|RunTrial|MakeScene|PrepareFlight|MetricsRecorder)\b'
status=0
check() {  # check <binary> <expect: absent|present>
  local bin=$1 expect=$2 libs syms
  libs=$(ldd "$bin" | grep -Eo "$forbidden_libs" | sort -u | tr '\n' ' ')
  # Defined symbols only (text, data): an undefined one would also show up as a library above.
  syms=$(nm -C --defined-only "$bin" | grep -Eo "$forbidden_symbols" | sort -u | tr '\n' ' ')
  if [[ $expect == absent ]]; then
    if [[ -n "$libs$syms" ]]; then
      echo "FAIL: $(basename "$bin") links simulator code: ${libs}${syms}"
      status=1
    else
      echo "ok: $(basename "$bin") links no simulator, scene, Embree or Assimp code"
    fi
  else
    if [[ -z "$libs$syms" ]]; then
      echo "FAIL: the check sees nothing in $(basename "$bin") (libs '${libs}', symbols '${syms}')"
      status=1
    else
      echo "ok: $(basename "$bin") links ${libs}and ${syms}(as the simulator should)"
    fi
  fi
}
check "$node" absent
check "$bridge" present
exit $status
