from setuptools import find_packages, setup

package_name = 'whip_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Whip project maintainers',
    maintainer_email='maintainers@whip-project.org',
    description=(
        "What the plant, controller and optimiser share, without nodes: the study's "
        'constants, the movement type, tick timing, the lockstep transport and the '
        'physics/control tick loop.'
    ),
    license='Apache-2.0',
)
