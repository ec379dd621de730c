# Sourced by the recording benchmarks (run.sh, lockstep.sh): removes the shared-memory port files
# of DDS domain $1 only, as dds::remove_shm_ports does, so other sessions' domains are left alone.
clean_domain_shm() {
  local base=$((7400 + 250 * $1)) p files=()
  for ((p = base; p < base + 250; ++p)); do
    files+=("/dev/shm/fastrtps_port$p" "/dev/shm/sem.fastrtps_port${p}_mutex")
  done
  rm -f "${files[@]}"
}
