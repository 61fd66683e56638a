<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS's default participant for the system's processes (scripts/env.sh names it in Fast DDS 2's
     FASTRTPS_DEFAULT_PROFILES_FILE). A killed process's participant leaves the graph after
     leaseDuration, not Fast DDS's 20 s: the fallback by which a death is seen when a
     killed writer's liveliness lapse is not (a participant whose event thread waits on a
     dead peer's shared-memory port hears no lapse until that peer is removed). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <participant profile_name="whip_participant" is_default_profile="true">
        <rtps>
            <builtin>
                <discovery_config>
                    <leaseDuration><sec>3</sec></leaseDuration>
                    <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
                </discovery_config>
            </builtin>
        </rtps>
    </participant>
</profiles>
