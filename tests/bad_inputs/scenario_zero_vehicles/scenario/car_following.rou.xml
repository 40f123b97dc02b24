<routes>
</routes>
