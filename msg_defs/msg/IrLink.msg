# One IR transmission delivered during a tick: sender -> receiver.

uint16 sender_id
uint16 receiver_id
