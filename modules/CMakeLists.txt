# One room per concern (docs/architecture.md section 1). Rooms that have not landed are skipped.
quadpips_add_room(common)
quadpips_add_room(perception)
quadpips_add_room(planning)
quadpips_add_room(control)
