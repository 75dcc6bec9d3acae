"""rosbag2-compatible MCAP: record, info, play, plot, export."""
