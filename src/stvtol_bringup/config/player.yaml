# player node (stvtol_bringup): .venv/bin/player --ros-args --params-file src/stvtol_bringup/config/player.yaml -p bag:=bags/<run>
player:
  ros__parameters:
    bag: ""                        # bag directory (required)
    rate: 1.0                      # playback speed factor
    start_offset_s: 0.0            # skip the beginning of the bag [s, bag time]
    topics: ["/"]                  # names or prefixes to play ("/" = all)
    remappings: [""]               # "/from:=/to" output renames
    loop: false
    publish_clock: false           # /clock with the bag time (recorded /clock then not replayed)
    clock_rate_hz: 100.0
    start_delay_s: 0.5             # wall delay before the first message (discovery) [s]
    wait_for_subscribers: 0        # wait until every output topic has this many subscribers
    queue_depth: 1000              # publisher keep-last depth [messages]
    poll_period_s: 0.001           # scheduler period [s, wall clock]
    exit_on_end: true              # end the process after the last message (no loop)
