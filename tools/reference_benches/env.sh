# Sourced by the run.sh scripts: locates the PyPI-installed Pinocchio / MuJoCo
# and an Eigen 3.4 header tree.
VENV=${VENV:-/work/pyvenv}
SITE=$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
CMEEL="$SITE/cmeel.prefix"
MUJOCO_DIR="$SITE/mujoco"
# Eigen: the pin / libpinocchio wheels do not pull in cmeel-eigen (it is only a
# build extra), so fall back to a system eigen3, else fetch the cmeel-eigen
# 3.4.1 wheel with pip into a cache folder (headers only, nothing installed).
if [ -d "$CMEEL/include/eigen3/Eigen" ]; then
  EIGEN_INC="$CMEEL/include/eigen3"
elif [ -d /usr/include/eigen3/Eigen ]; then
  EIGEN_INC=/usr/include/eigen3
else
  EIGEN_CACHE=${EIGEN_CACHE:-${TMPDIR:-/tmp}/mechlab-refbench-eigen}
  if [ ! -d "$EIGEN_CACHE/cmeel.prefix/include/eigen3/Eigen" ]; then
    mkdir -p "$EIGEN_CACHE/whl"
    "$VENV/bin/pip" download -q --no-deps -d "$EIGEN_CACHE/whl" cmeel-eigen==3.4.1
    "$VENV/bin/python" -c "import zipfile,glob,sys; zipfile.ZipFile(glob.glob(sys.argv[1]+'/whl/cmeel_eigen-*.whl')[0]).extractall(sys.argv[1])" "$EIGEN_CACHE"
  fi
  EIGEN_INC="$EIGEN_CACHE/cmeel.prefix/include/eigen3"
fi
