# The shipped launch file with the three real nodes.
kinema_test(launch/pipeline_test LIBS kinema::msgs LABELS integration
            BINS kinema_launch kinema_generation kinema_retarget kinema_sim)
# launch/run.sh from this build tree (--no-setup): every program it runs.
kinema_test(launch/run_script_test LIBS kinema::motion LABELS integration
            BINS kinema_launch kinema_bag kinema_prompt kinema_convert kinema_generation
                 kinema_retarget kinema_sim kinema_web)
# launch/use_published_weights.sh on a release folder made of the parity fixtures' checkpoints.
kinema_test(launch/published_weights_test LIBS kinema::model kinema::msgs LABELS integration
            BINS kinema_generation)
