quadpips_add_room(executive)
quadpips_add_room(cli)
quadpips_add_room(stack)
quadpips_add_room(eval)
