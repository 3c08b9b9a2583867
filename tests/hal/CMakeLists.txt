# Robot-driver backends of the HAL (label hal).
quadpips_add_room(driver)
quadpips_add_room(go2)
quadpips_add_room(can)
quadpips_add_room(log)
