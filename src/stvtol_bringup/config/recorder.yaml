# recorder node (stvtol_bringup): .venv/bin/recorder --ros-args --params-file src/stvtol_bringup/config/recorder.yaml
recorder:
  ros__parameters:
    output: ""                     # bag directory; "" = bags/run_<UTC date>_<time>
    topics: ["/stvtol/run/info"]   # recorded by name
    prefixes: ["/stvtol", "/wind", "/fawg", "/mocap", "/clock"]   # and everything below these
    queue_depth: 1000              # keep-last depth of every subscription [messages]
    discovery_period_s: 0.2        # graph polling for new topics [s, wall clock]
    flush_period_s: 0.5            # chunk pushed to disk at least this often [s, wall clock]
    chunk_size_bytes: 262144       # MCAP chunk size [bytes]
    compression: none              # none | zstd | lz4
    status_period_s: 1.0           # /stvtol/recorder/status diagnostics period [s, wall clock]
