emitters: [{wifi_mac: "02:00:00:00:00"}]
