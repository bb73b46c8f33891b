# Sourced by run_vs_colmap.sh and run_vs_colmap4.sh: their common flags
# [--build B] [--threads N] [--max-image-size N] [--keep DIR] IMAGES
# [OBSFM_FLAG...], the working folder and the image count. Sets build,
# threads, size, dir, images, n and leaves the obsfm flags in "$@".
build=build threads=2 size=3200 keep=""
while (($# > 0)); do
  case $1 in
    --build) build=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --max-image-size) size=$2; shift 2 ;;
    --keep) keep=$2; shift 2 ;;
    *) break ;;
  esac
done
if (($# < 1)); then
  echo "usage: $0 [--build B] [--threads N] [--max-image-size N] [--keep DIR] IMAGES [OBSFM_FLAG...]" >&2
  exit 2
fi
images=$1; shift
if [[ -n $keep ]]; then dir=$keep; mkdir -p "$dir"; else
  dir=$(mktemp -d); trap 'rm -rf "$dir"' EXIT
fi
export QT_QPA_PLATFORM=offscreen
n=$(find "$images" -maxdepth 1 -type f | wc -l)
now() { date +%s.%N; }
